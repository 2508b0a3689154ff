"""harness.guidance"""
