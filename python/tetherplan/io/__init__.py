"""Files: task files (`tetherplan.task/1`, schema and semantic checks) and
result files (`tetherplan.result/1`)."""
