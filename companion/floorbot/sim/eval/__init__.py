"""Ground-truth evaluation of a simulated run: coverage and its plot."""
