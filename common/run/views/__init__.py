"""What a finished run shows: the episodes GIF, the tracking plot, the embedding's quality."""
