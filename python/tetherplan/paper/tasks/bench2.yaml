# Table I benchmark 2 of the paper: the tool, hanging at rest from the
# balancer, is taken to goals 2, 1, 3 of ../goals.yaml in that order.
# Everything else is the default (docs/task_format.md): NEXTAGE, the
# screwdriver, balancer at (0.45, 0, 1.80), right arm holding, seed 0.
format: tetherplan.task/1
goal_set: ../goals.yaml
goals: [2, 1, 3]
