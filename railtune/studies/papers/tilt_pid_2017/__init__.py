"""tilt-pid-2017 — Hassan, Zolotas & Margetts (2017), optimised PID control for tilting trains (SSCE): the
ARB tilt study reproduced, and its Table 4 re-optimised.

Modules by role: :mod:`.data` (the published values), :mod:`.config` (scenario, run settings, the study's
names), :mod:`.compute` (every number of Tables 5–6 and the figures), :mod:`.tables` (the scorecards of the
printed controllers: Tables 5–6, §4.1, rankings, Table 3 constraints), :mod:`.design` (Table 4
re-optimised, the robustness data of Tables 8–9 and Figs 14–15, the FO-PID), :mod:`.design_tables` (their
scorecards), :mod:`.figures` and :mod:`.run` (``railtune reproduce tilt-pid-2017``: compute, draw and write).
"""
