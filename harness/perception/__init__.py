"""The detectors: the paper's CLAHE and Faster R-CNN (training, ONNX export, evaluation, model card), the reference detectors and the latency pipeline."""
