"""The built-in estimators and controllers: the paper's Kalman filter and PID state controller, the improved controller and its pad tracker."""
