"""One-off studies (not installed; run from the repository root, ``python -m experiments.<name>``)."""
