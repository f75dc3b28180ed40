"""prctl._runtime: the machinery every layer shares (no physics).

* ``cache``: the persistent compile cache and the per-model Function cache;
* ``engine``: points -> rows, serially, on local processes or on a dask cluster (resumable);
* ``threads``: the thread-count policy; ``formats``: the one CSV writer; ``schema``: the one TOML validator;
  ``lazy``: lazy exports of a package.
"""
