"""The paper's two simulated cases (Section IV) and its 4-panel response figure (Figs. 2 and 3)."""

from pendulum.paper._cases import CASES, Case, paper_case
from pendulum.paper._figures import response_figure

__all__ = ["CASES", "Case", "paper_case", "response_figure"]
