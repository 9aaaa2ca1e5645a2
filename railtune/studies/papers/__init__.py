"""The reproductions of the published papers, one package per paper.

The study-file (TOML) engine is not here: it is ``railtune.studies.toml_*``.
"""
