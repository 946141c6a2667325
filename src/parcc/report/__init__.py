"""``parcc report``: the paper's statistics and figures from a studio database."""

from .analysis import Participant, analyse, includes, load_participants
from .study import write_report

__all__ = ["Participant", "analyse", "includes", "load_participants", "write_report"]
