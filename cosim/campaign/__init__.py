"""Fault-injection and robustness campaigns of the closed vehicle loop on Dask distributed:
the spec (TOML), its design, the runs on a LocalCluster or an existing cluster, the files
written as runs finish, and the results table, summaries and plots."""

from .executor import CampaignRun, run_campaign
from .replay import replay, replay_run
from .results import CampaignSummary, summarise_campaign
from .spec import CampaignSpec, example_spec_path, load_spec

__all__ = ["CampaignRun", "CampaignSpec", "CampaignSummary", "example_spec_path", "load_spec",
           "replay", "replay_run", "run_campaign", "summarise_campaign"]
