"""The controllers: eq. 8's task-space torques, the constrained QP, and their shared parts."""
