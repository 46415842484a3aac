"""Built-in balance controllers (``surena_controllers``), registered through entry points like any plugin."""

import surena_sim  # noqa: F401 - first: its import sets the package's defaults (one BLAS thread) before scipy loads
