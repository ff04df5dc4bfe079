"""``rcll sweep``: the thesis's experiment (sections 7.1-7.3) as a plan of seeded matches played
by worker processes (local or a dask cluster) into a resumable folder, and its report (the
results table, box-plot statistics, the figures of chapter 7 and our findings next to the
thesis's)."""
