"""Tests that kill surviving mutants (make mutate) of the interval code, through its public API."""
