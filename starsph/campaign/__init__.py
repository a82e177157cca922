"""Campaigns: sweeps of runs defined by one YAML file, run as one MPI batch, resumable.

>>> camp = load_campaign("campaigns/quickstart.yaml")
>>> [m.name for m in camp.members]
['mu_inf', 'mu_10', 'mu_3']
>>> status = run_campaign(camp, "runs/quickstart")      # one after another without mpirun

``campaigns/README.md`` describes the file format and the folder layout.  The names below are
imported on first use, so that ``starsph --help`` stays fast.
"""
import importlib

_EXPORTS = {
    "Campaign": "spec", "CampaignError": "spec", "Member": "spec", "campaign_from_text": "spec",
    "load_campaign": "spec", "recorded_campaign": "spec", "run_campaign": "runner",
    "status_table": "layout", "write_summary_csv": "layout", "sbatch_script": "batch",
}
__all__ = list(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
