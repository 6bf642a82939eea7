"""Components for testing masters (ours and others'): fault injection."""
