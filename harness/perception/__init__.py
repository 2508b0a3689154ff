"""harness.perception"""
