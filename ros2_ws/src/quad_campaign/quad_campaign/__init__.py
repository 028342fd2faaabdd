"""quad_campaign: declarative experiment campaigns over the quadstack cores, run on Ray.

    import quad_campaign
    table = quad_campaign.run("smoke", workers=2)          # pyarrow.Table, one row per trial
    camp = quad_campaign.load_campaign("paper_table4", seeds=2)

Core modules (no rclpy): ``spec`` (campaign files), ``trials`` (trial kinds), ``engine`` (Ray),
``results`` (table, summary), ``figures``; ``cli`` is the ``campaign`` command.
"""
from .engine import CampaignInterrupted, CampaignRun, execute, run, session
from .spec import Campaign, CampaignError, available_campaigns, load_campaign
from .trials import KINDS

__all__ = ["run", "execute", "session", "load_campaign", "available_campaigns", "Campaign", "CampaignError",
           "CampaignRun", "CampaignInterrupted", "KINDS"]
