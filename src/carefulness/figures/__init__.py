"""Every figure of the report: Fig. 2 to 7 and the anticipation curve (PNG and SVG, deterministic).

* :mod:`carefulness.figures.style`: the matplotlib set-up (headless, byte-stable files, the synthetic mark).
* :mod:`carefulness.figures.motion`: Fig. 2 (duration and peak speed) and Fig. 4 (demonstrations with the models).
* :mod:`carefulness.figures.beliefs`: Fig. 5 (beliefs over time), Fig. 6 (confusion matrices), anticipation.
* :mod:`carefulness.figures.pipeline`: Fig. 3 (the rule graph).
* :mod:`carefulness.figures.setup`: Fig. 7 (the simulated setup).
"""
