"""CI: the example, executed as a notebook, shows a figure and at least one HTML result.

``python .ci/check_notebook.py EXECUTED.ipynb`` (made with jupytext and nbconvert --execute).
"""

import json
import sys

cells = json.load(open(sys.argv[1]))["cells"]
outputs = [o for c in cells if c["cell_type"] == "code" for o in c.get("outputs", [])]
errors = [o for o in outputs if o["output_type"] == "error"]
assert not errors, errors
kinds = {k for o in outputs for k in o.get("data", {})}
assert "image/png" in kinds, f"no figure in the executed notebook: {sorted(kinds)}"
assert "text/html" in kinds, f"no HTML result in the executed notebook: {sorted(kinds)}"
print(f"notebook: {len(cells)} cells executed; outputs {', '.join(sorted(kinds))}")
