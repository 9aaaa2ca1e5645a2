"""The first wave's module name of the study-file engine: a documented alias of :mod:`railtune.studies.files`
(kept so that scripts importing ``railtune.studies.toml_study`` keep working)."""

from railtune.studies.files import *  # noqa: F403
from railtune.studies.files import __all__  # noqa: F401
