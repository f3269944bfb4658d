"""Command-line tools of crane_absorber (each module has main(argv=None) -> int)."""
