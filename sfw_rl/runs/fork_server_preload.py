"""What the project's fork server imports before it forks any worker (:mod:`sfw_rl.runs.workers`).

The training app imports everything a worker unpickles (the env factory and its parts, TorchRL's
collectors, the background evaluator), so importing it here once spares every worker those imports.

A worker forked from the server then re-runs the parent's main module as ``__mp_main__`` (multiprocessing
does so that objects pickled from ``__main__`` resolve in the child). When the parent is one of this
package's apps (``python -m sfw_rl.train``), the server has already imported that module, and runpy
warns in every worker that "'sfw_rl.train' found in sys.modules after import of package 'sfw_rl', but prior
to execution ...; this may result in unpredictable behaviour". Here it is harmless: the re-run defines the
app's functions a second time under ``__mp_main__`` and its main guard keeps it from running. So that one
message is silenced, in the server and the workers it forks only (they inherit its warning filters).
"""

import warnings

warnings.filterwarnings("ignore", message=r"'sfw_rl\.[\w.]+' found in sys\.modules after import of package 'sfw_rl'",
                        category=RuntimeWarning)

import sfw_rl.train  # noqa: E402, F401  (it is this import that makes each worker's re-run warn)
