"""What a person reads: metrics, results folders, figures."""
