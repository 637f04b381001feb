# stimuli tests
