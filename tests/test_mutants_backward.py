"""Tests that kill surviving mutants (make mutate) of the backward code, through its public API."""
