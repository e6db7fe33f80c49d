"""pytest collects the docs' Markdown pages as doctests; the Sphinx configuration is not a test."""

collect_ignore = ["conf.py"]
collect_ignore_glob = ["_ext/*", "_build/*"]
