# stimuli/gl: filled in by its issue.
