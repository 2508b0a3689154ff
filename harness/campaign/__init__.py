"""harness.campaign"""
