"""Stage aggregate: evaluation, metrics, figures and the Markdown report."""
