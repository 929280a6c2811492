"""Presenting: what reads the results files ``eval`` writes and shows them.

    report       the markdown report in the paper's layout and its figures (``report``)
    placement    which runs each table and figure places, and why it leaves the others out
    beyond       the section beyond the paper: the questions of ``eval.questions``, with intervals
    table        markdown tables (Table floors), the paper's number beside ours
    plots        the paper's figures (Fig. 1, 2a, 2b);  curve_plots: the compute-matched figures
    paper        the paper's published numbers
    ompl_log     OMPL's benchmark log of results files (``export-ompl``; Planner Arena)

Imports run one way: ``report`` reads ``eval`` (runs, results, provenance, bootstrap, curves,
orderings), never the reverse (tests/test_import_graph.py).
"""
