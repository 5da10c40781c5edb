"""`footfall view`: a live browser view of a policy walking, on the evaluation control loop."""
