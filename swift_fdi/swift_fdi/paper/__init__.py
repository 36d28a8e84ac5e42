"""The paper's study: its flights, its five tests rerun, the report beside its tables, and
the plots of its figures (its tables as data in ``data/paper_results.json``)."""
