"""Pictures of trained models: attention heatmaps (paper Figure 6), rollout videos and learning curves (Figures 4-5).

Figures are drawn on :class:`matplotlib.figure.Figure` objects directly (Agg canvas, no pyplot state, no display);
matplotlib and imageio are the ``render`` extra (``pip install sb3-dair[render]``).
"""

from sb3_dair.plots.attention import entity_labels, plot_attention_episode, plot_attention_step
from sb3_dair.plots.curves import load_run, parse_run_specs, plot_learning_curves
from sb3_dair.plots.video import draw_attention_bars, overlay_attention, write_video

__all__ = [
    "draw_attention_bars",
    "entity_labels",
    "load_run",
    "overlay_attention",
    "parse_run_specs",
    "plot_attention_episode",
    "plot_attention_step",
    "plot_learning_curves",
    "write_video",
]
