"""harness.dynamics"""
