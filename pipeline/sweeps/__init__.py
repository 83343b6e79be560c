"""Sweeps: one study run over many parameter values, subjects or trials, on Dask (``docs/sweeps.md``).

A layer above :mod:`pipeline.studies`, which it runs: a sweep file (:mod:`~pipeline.sweeps.sweep_file`)
names a base study and its variations; :mod:`~pipeline.sweeps.variants` turns them into variants, each
a study validated as a study file is, made in memory; :mod:`~pipeline.sweeps.worker` solves batches of
them on a Dask worker, sharing what they share; :mod:`~pipeline.sweeps.table` and
:mod:`~pipeline.sweeps.sweep_folder` keep one row per variant in a folder that an interrupted sweep
resumes; :mod:`~pipeline.sweeps.plots` draws the table; :mod:`~pipeline.sweeps.command` is the
``sweep`` command. Only the command imports Dask.
"""
