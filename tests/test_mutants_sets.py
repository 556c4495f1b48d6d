"""Tests that kill surviving mutants (make mutate) of the sets code, through its public API."""
