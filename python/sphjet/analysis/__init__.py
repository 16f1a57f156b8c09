"""Analysis of sphjet runs: sheet diagnostics for impinging jets (:mod:`sphjet.analysis.jets`)
and the drops of a spray (:mod:`sphjet.analysis.spray`)."""
