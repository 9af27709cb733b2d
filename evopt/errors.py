"""The one error type for bad user input: the CLI turns it into exit code 2 and one line."""


class InputError(ValueError):
    """Bad input: a problem file, solver file, cycle file or command-line value.

    ``str(err)`` is a single line naming the source (file and line where known), the key and
    what is wrong.
    """

    def __init__(self, source: str, key: str | None, problem: str):
        self.source, self.key, self.problem = source, key, problem
        where = f"{source}: {key}" if key else source
        super().__init__(" ".join(f"{where}: {problem}".splitlines()))  # one line, whatever was echoed
