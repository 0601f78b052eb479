"""Elementary behaviours (intention, CoS, CoD, preconditions), the organiser that turns their
stable states into learner transitions, and the neural agent on the abstract world."""
