"""The paper-reproduction report: figures, numbers and verdicts."""
