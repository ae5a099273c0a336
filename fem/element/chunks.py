"""Run a batched element kernel over chunks of elements on every core.

numpy releases the GIL inside its array loops (matmul, ufuncs, einsum), so a thread per core
computing disjoint chunks of the element arrays scales: the hex20 stiffness of the 90 240-DOF
tube takes 0.30 s on two threads against 0.60 s on one. Each kernel writes only its own slice
of the output arrays, so the result does not depend on the thread schedule. BLAS is held at one
thread per worker meanwhile (the kernels' products are small; nested pools would oversubscribe).
"""

import os
from concurrent.futures import ThreadPoolExecutor
from typing import Callable

from threadpoolctl import threadpool_limits


def for_each_chunk(kernel: Callable[[slice], None], n_elements: int, chunk: int) -> None:
    """Call ``kernel(slice)`` for consecutive slices of ``chunk`` elements covering
    0..n_elements, on up to os.cpu_count() threads; exceptions propagate."""
    slices = [slice(s, min(s + chunk, n_elements)) for s in range(0, n_elements, chunk)]
    workers = min(len(slices), os.cpu_count() or 1)
    with threadpool_limits(limits=1, user_api="blas"):
        if workers <= 1:
            for s in slices:
                kernel(s)
            return
        with ThreadPoolExecutor(workers) as pool:
            for future in [pool.submit(kernel, s) for s in slices]:
                future.result()
