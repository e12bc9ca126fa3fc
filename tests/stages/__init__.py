"""Tests run over every registered stage (topgrasp.registry.STAGES)."""
