"""The paper's two cases (Section IV), its 4-panel response figure (Figs. 2 and 3), overlays and animations."""

from pendulum.paper._animation import animation_frame_times, cart_pole_frame, save_animation
from pendulum.paper._cases import CASES, Case, paper_case
from pendulum.paper._figures import comparison_figure, response_figure

__all__ = [
    "CASES",
    "Case",
    "animation_frame_times",
    "cart_pole_frame",
    "comparison_figure",
    "paper_case",
    "response_figure",
    "save_animation",
]
