"""The core layer: the compiled controller (:mod:`omrctl._omrctl`, re-exported by
:mod:`omrctl`) and what every other layer reads beside it: parameter files
(:mod:`.params_io`), the paper's constants and run conventions (:mod:`.defaults`), the
array types (:mod:`._typing`), a progress bar (:mod:`.progress`), the machine a figure
ran on (:mod:`.machine`) and the numpy oracle of the step (:mod:`.numpy_step`).

It imports nothing of the package but the compiled module (docs/ARCHITECTURE.md, "Python
layers")."""
