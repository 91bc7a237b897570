"""One printer per code target, each reading :mod:`derivations.codegen.ir` kernels.

* :mod:`~derivations.codegen.backends.numpy`: Python functions over NumPy arrays (masked
  branches), long kernels split by :mod:`~derivations.codegen.backends.numpy_split`;
* :mod:`~derivations.codegen.backends.c`: the standalone C99 kernel, its main kernels in
  the real arithmetic of :mod:`~derivations.codegen.backends.c_real`.

A new target (array API, PyTorch, JAX) adds a module here that prints a kernel's steps
and outputs, and a ``render_<target>`` beside :func:`derivations.codegen.files.render_numpy`
that reads :mod:`derivations.codegen.registry`.
"""
