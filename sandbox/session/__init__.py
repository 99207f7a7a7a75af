"""One tab's sandbox without viser: its state, the scenario document, the commands
that edit it, undo, and loading and saving files."""
