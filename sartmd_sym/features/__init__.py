"""Product features the command line calls: design (the flowchart), optimize (a device's tuning
optimum), compare (devices and rivals side by side), design_space (a grid of designs) and
ensemble (runs over seeds or records). The paper's study and reports are `sartmd_sym.experiments`.
"""
