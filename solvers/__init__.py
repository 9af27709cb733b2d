"""The shipped solver configurations (TOML), installed as the package evopt.data.solvers."""
