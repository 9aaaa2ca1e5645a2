"""From design to the train (issue 17): digital controllers, their C code and test vectors.

* :mod:`railtune.implementation.digital` — any designed SISO controller discretised (Tustin, prewarped
  Tustin, zero-order hold, matched pole-zero) and realised as second-order sections;
* :mod:`railtune.implementation.ccode` — self-contained C99 source of a digital controller (init/step/reset, no
  allocation), a test-vector file and a check program;
* :mod:`railtune.implementation.fixedpoint` — the coefficients in per-section Q formats of a word length: pole
  movement, stability, the change of K(e^{jωT}), the smallest word within a tolerance;
* :mod:`railtune.implementation.sampled` — the exact sampled-data assessment of a vertical vehicle with its
  digital controller (ZOH, computation delay), and the lowest sample rate within a tolerance.
"""
