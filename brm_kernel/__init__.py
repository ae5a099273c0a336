"""The shared kernel, the ground floor every package stands on: the error vocabulary
(``errors``), the command-line exit-code contract and runner (``cli``), atomic writes, directory
generations and the ``--out`` lock (``atomic``), readers no file can crash (``safe_read``),
rigid-body math (``rigid_body``), the thesis's quoted numbers (``thesis``) and a package's
re-exports loaded on first use (``lazy``). It imports no
other project package, and none of pandas, matplotlib or numba."""

__all__: list = []
