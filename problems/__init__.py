"""The shipped problem files (TOML), installed as the package evopt.data.problems."""
