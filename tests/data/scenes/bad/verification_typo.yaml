objects:
  - model: ../model_stub.yaml
recognition:
  verification:
    inlier_tol: 0.003
