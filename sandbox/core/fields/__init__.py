"""The thesis's potentials: attraction (2.1.3), the log barrier and its compiled sum."""
