"""Development tools, outside the installed package: the browser bench
(``python -m benchmarks.browser``), the load tool (``python -m benchmarks.loadtest``)
with its tab drivers, and the memory census."""
