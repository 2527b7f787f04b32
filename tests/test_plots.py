"""Figures as PNG: cropped to what they draw, as matplotlib's bbox_inches="tight" crops them."""

import io

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

from traversability.plots import figure_bytes, plt


def tight_png(fig, dpi=110) -> Image.Image:
    """What matplotlib's own tight crop gives for this figure."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return Image.open(buffer)


def line_figure():
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(np.arange(10), np.sin(np.arange(10)))
    ax.set(title="the title a reader sees", xlabel="x (m)", ylabel="height (cm)")
    fig.tight_layout()
    return fig


def test_a_figure_is_cropped_as_savefig_tight_crops_it():
    ours = np.asarray(Image.open(io.BytesIO(figure_bytes(line_figure()))).convert("RGB")).astype(int)
    theirs = np.asarray(tight_png(line_figure()).convert("RGB")).astype(int)
    assert abs(ours.shape[0] - theirs.shape[0]) <= 2 and abs(ours.shape[1] - theirs.shape[1]) <= 2
    height, width = min(ours.shape[0], theirs.shape[0]) - 1, min(ours.shape[1], theirs.shape[1]) - 1
    # the same picture, up to a pixel's shift and its anti-aliasing
    difference = min(
        np.abs(ours[a : a + height, b : b + width] - theirs[c : c + height, d : d + width]).mean()
        for a in (0, 1)
        for b in (0, 1)
        for c in (0, 1)
        for d in (0, 1)
    )
    assert difference < 3
    # white margins of about savefig.pad_inches (0.1 in, 11 px) around the drawing, not the canvas's
    assert ours.shape[1] < 6 * 110 and (ours[:3] == 255).all()


def test_what_lies_outside_the_canvas_is_kept():
    fig = line_figure()
    fig.text(1.1, 0.5, "a note right of the figure")
    ours = Image.open(io.BytesIO(figure_bytes(fig)))
    other = line_figure()
    other.text(1.1, 0.5, "a note right of the figure")
    assert ours.size == tight_png(other).size and ours.size[0] > 6 * 110


def test_a_figure_made_without_pyplot_is_drawn_too():
    fig = Figure(figsize=(3, 2))
    fig.add_subplot().plot([0, 1], [1, 0])
    image = Image.open(io.BytesIO(figure_bytes(fig, dpi=50)))
    assert image.format == "PNG" and 100 < image.size[0] <= 150
