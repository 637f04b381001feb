# protocols: filled in by its issue.
