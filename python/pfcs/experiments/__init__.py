"""Experiments from the paper, rebuilt on data pfcs can load.

* :mod:`pfcs.experiments.handwriting` -- the paper's handwriting experiment (Table I) on
  "words" chained from the LASA handwriting shapes.
* :mod:`pfcs.experiments.library` -- a library of 20 recorded sub-tasks (every
  table-setting demonstration under its own name) and a task of 20 sub-tasks made of the
  four recordings played one after another.
"""
