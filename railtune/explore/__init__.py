"""The interactive design explorer (``railtune explore``): a local web page on which a design point moves
parameter by parameter and every metric and figure follows (issue 18).

:mod:`.session` is the model (one design point through the spec layer, the metrics of ``railtune assess``),
:mod:`.views` the figures' data, :mod:`.app` the Bokeh page, :mod:`.server` the local server,
:mod:`.toml_out` and :mod:`.snapshots` what "save design" and "add to report" write. This package module stays
light (the CLI's parser reads it): ``from railtune.explore.session import ExploreSession``.
"""

#: The vehicles ``railtune explore`` offers and the family each starts with.
DEFAULT_FAMILY = {"quarter-car": "self-zero-skyhook", "tilt": "pid", "side-view": "self-zero-skyhook"}
EXPLORE_KINDS = tuple(DEFAULT_FAMILY)

__all__ = ["DEFAULT_FAMILY", "EXPLORE_KINDS"]
