"""Experiments from the paper, rebuilt on data pfcs can load.

* :mod:`pfcs.experiments.handwriting` -- the paper's handwriting experiment (Table I) on
  "words" chained from the LASA handwriting shapes.
"""
