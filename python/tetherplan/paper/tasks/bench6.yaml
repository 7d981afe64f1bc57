# Table I benchmark 6 of the paper: the tool, hanging at rest from the
# balancer, is taken to goals 5, 4, 1 of ../goals.yaml in that order.
# Everything else is the default (docs/task_format.md): NEXTAGE, the
# screwdriver, balancer at (0.45, 0, 1.80), right arm holding, seed 0.
format: tetherplan.task/1
goal_set: ../goals.yaml
goals: [5, 4, 1]
