"""Text measured and shaped once per process, for all of a run's figures (not in the paper; issue 21 row 11).

matplotlib caches a text's size per renderer, and every figure has its own renderer; the shaping of a string
into glyphs (FreeType, about 40 us a glyph here) is not cached at all. A run's seven figures repeat the same
strings (the title, the axis labels, most tick labels), so :class:`TextCachedCanvas`, an Agg canvas, draws with a
renderer that keeps both for the whole process: the size of (string, font, dpi) and, where matplotlib shapes
with ``FT2Font._layout`` (3.11 and later), the glyphs and their offsets of (font, size, dpi, string). Both are
pure functions of their keys, so the pixels are the ones plain Agg draws (tests/test_figures.py compares them).
Imports matplotlib: only :mod:`driftlab.plots` imports this, when it draws.
"""

from __future__ import annotations

import matplotlib as mpl
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg, get_hinting_flag
from matplotlib.font_manager import fontManager, get_font
from matplotlib.ft2font import FT2Font

MAX_ENTRIES = 4096
"""Entries kept in each cache (a run draws a few hundred distinct strings); beyond it the cache is emptied."""
_SIZES: dict[tuple, tuple[float, float, float]] = {}
_GLYPHS: dict[tuple, tuple] = {}
_HEIGHTS: dict[tuple, tuple] = {}
SHAPES = all(hasattr(RendererAgg, a) for a in ("_draw_text_glyphs_and_boxes", "_prepare_font")) and \
    hasattr(FT2Font, "_layout")
"""Whether this matplotlib shapes text with ``FT2Font._layout`` (3.11+): then the glyphs are cached too."""


def _remember(cache: dict, key, value):
    if len(cache) >= MAX_ENTRIES:
        cache.clear()
    cache[key] = value
    return value


class TextCachedRenderer(RendererAgg):
    """Agg, with the sizes and glyphs of its texts shared by every renderer of the process (module doc)."""

    def get_text_width_height_descent(self, s, prop, ismath):
        if ismath:  # mathtext and TeX: as Agg does (a run's figures have none)
            return super().get_text_width_height_descent(s, prop, ismath)
        key = (s, prop.copy(), self.dpi, get_hinting_flag(),  # a copy: FontProperties is mutable
               mpl.rcParams.get("text.hinting_factor"), mpl.rcParams.get("text.kerning_factor"))  # get_font's
        hit = _SIZES.get(key)
        return hit if hit is not None else _remember(_SIZES, key, super().get_text_width_height_descent(s, prop, ismath))

    def _get_font_height_metrics(self, prop):
        """The font's ascent, descent and line gap, px, from its OS/2 (else hhea) table: what ``Text._get_layout``
        (matplotlib 3.11) reads from the font for every text at every draw, unless its renderer has this method."""
        key = (prop.copy(), self.dpi)
        hit = _HEIGHTS.get(key)
        if hit is not None:
            return hit
        font = get_font(fontManager._find_fonts_by_props(prop))
        metrics = (None, None, None)
        for table_name, gap, ascent, descent in (("OS/2", "sTypoLineGap", "sTypoAscender", "sTypoDescender"),
                                                 ("hhea", "lineGap", "ascent", "descent")):
            table = font.get_sfnt_table(table_name)
            if table is not None:
                scale = prop.get_size_in_points() * self.dpi / 72 / font.get_sfnt_table("head")["unitsPerEm"]
                metrics = (table[ascent] * scale, -table[descent] * scale, table[gap] * scale)
                break
        return _remember(_HEIGHTS, key, metrics)

    def draw_text(self, gc, x, y, s, prop, angle, ismath=False, mtext=None):
        if ismath or not SHAPES:
            return super().draw_text(gc, x, y, s, prop, angle, ismath, mtext)
        # RendererAgg.draw_text (matplotlib 3.11) with its FT2Font._layout looked up first
        font = self._prepare_font(prop)
        features = mtext.get_fontfeatures() if mtext is not None else None
        language = mtext.get_language() if mtext is not None else None
        size = prop.get_size_in_points()
        flags = get_hinting_flag()
        key = (font, size, self.dpi, s, flags, features, language)  # the font object: get_font keeps it
        glyphs = _GLYPHS.get(key)
        if glyphs is None:
            glyphs = _remember(_GLYPHS, key, tuple((item.ft_object, item.glyph_index, item.x, item.y) for item in
                                                   font._layout(s, flags=flags, features=features, language=language)))
        self._draw_text_glyphs_and_boxes(gc, x, y, angle, ((f, size, g, 0, 1, dx, dy) for f, g, dx, dy in glyphs), [])


class TextCachedCanvas(FigureCanvasAgg):
    """The Agg canvas of :mod:`driftlab.plots`: its renderer is a :class:`TextCachedRenderer`."""

    def get_renderer(self):
        w, h = self.get_width_height(physical=True)
        key = w, h, self.figure.dpi
        if self._lastKey != key:
            self.renderer = TextCachedRenderer(w, h, self.figure.dpi)
            self._lastKey = key
        return self.renderer
