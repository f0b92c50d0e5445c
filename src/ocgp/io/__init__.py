"""The bottom layer of files: run directories (:mod:`~ocgp.io.rundir`), their status
(:mod:`~ocgp.io.status`), append-only step logs (:mod:`~ocgp.io.steplog`). It imports only
:mod:`ocgp.errors` and libraries; every other layer may use it."""
