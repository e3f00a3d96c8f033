# The LightningModule: the network (model=...), the optimizer and scheduler groups. What is known
# only once the data is set up (the network's input groups, the class weights, the majority
# class) and the feature configuration are passed in at instantiate time (pedstate.training.run).
_target_: pedstate.training.module.MotionStateModule
_convert_: all  # plain containers: the checkpoint's hyperparameters load with weights_only=True
net: ${model}
optimizer: ${optimizer}
scheduler: ${scheduler.factory}
scheduler_interval: ${scheduler.interval}
