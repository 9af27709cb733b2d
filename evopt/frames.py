"""pandas, the optional extra behind every ``to_frame()``."""


def pandas():
    """The pandas module, or an ImportError that says how to install it."""
    try:
        import pandas as pd
    except ImportError:
        raise ImportError("to_frame() needs pandas: pip install 'evopt-sizing[pandas]'") from None
    return pd
