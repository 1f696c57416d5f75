"""The pictures of the feedback page: every legend entry shows its colour."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb

from framework.grading.checks import Drawing
from framework.grading.exports import _figure

COLOURS = {"an arrow": "tab:red", "a dot": "tab:green", "a path": "tab:purple",
           "a disc": "tab:orange"}


def test_each_legend_entry_has_a_swatch_of_its_colour():
    drawing = Drawing("four kinds", segments=(((0, 0), (1, 0.5), "an arrow", "tab:red"),),
                      points=(((0.5, -0.5), "a dot", "tab:green"),),
                      paths=((((0, 1), (1, 1)), "a path", "tab:purple"),),
                      circles=(((-1, 0), 0.2, "a disc", "tab:orange"),))
    figure, axes = _figure(drawing)
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    pixels = np.asarray(canvas.buffer_rgba())[..., :3] / 255.0
    legend = axes.get_legend()
    assert sorted(t.get_text() for t in legend.get_texts()) == sorted(COLOURS)
    height = pixels.shape[0]
    for text, handle in zip(legend.get_texts(), legend.legend_handles):
        # the swatch is left of its label: crop that strip of the rendered picture
        box = handle.get_window_extent(canvas.get_renderer())
        label = text.get_window_extent()
        assert box.width > 0, text.get_text()
        rows = slice(int(height - label.y1), int(height - label.y0) + 1)
        columns = slice(int(box.x0), int(label.x0))
        strip = pixels[rows, columns].reshape(-1, 3)
        want = np.array(to_rgb(COLOURS[text.get_text()]))
        # a disc is drawn at alpha 0.5 on white: its swatch is half way to white (a thin line is
        # antialiased: within 0.1 of its colour; the old invisible arrow swatch was 0.85 off)
        blended = 0.5 * want + 0.5 if text.get_text() == "a disc" else want
        nearest = np.min(np.abs(strip - blended).max(axis=1))
        assert nearest < 0.15, f"{text.get_text()}: no pixel of its colour beside the label"
