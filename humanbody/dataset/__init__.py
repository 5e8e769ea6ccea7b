"""Many trials: a manifest (``manifest``), one trial's steps into its folder (``trial_job``),
the summary table and page (``summary``), all of it on Dask (``run``)."""
