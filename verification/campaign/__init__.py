"""Verification campaigns: many flights over perturbed parameters, on Dask (docs/campaigns.md).

- :mod:`verification.campaign.spec`: the TOML spec, its checks (:class:`SpecError`) and the
  plan of flights (parameters drawn per sample from the campaign's seed).
- :mod:`verification.campaign.run`: batches as Dask tasks, one Parquet part per batch,
  resume; :mod:`verification.campaign.table`: the table's columns;
  :mod:`verification.campaign.summary`: ``summary.json``;
  :mod:`verification.campaign.figures`: stability maps, margin histograms, tracking.

``sectorpilot campaign`` (:mod:`gcs_tools.campaign_cmd`) is the command line; ``sectorpilot
report DIR`` turns a campaign into a report.
"""
