# The leaderboard's learned rows (docs/results/learners.md), reproducible; run from the
# repository root with the train extra (and the jax extra for SBX):
#
#   make -f scripts/leaderboard.mk -j2 rows        # retrain each shipped tuned config, 5 seeds each,
#                                                  # and evaluate them into $(OUT)/leaderboard_<env>.csv
#   make -f scripts/leaderboard.mk -j2 sweeps PG=postgresql://USER@HOST/DB
#                                                  # rerun every sweep (two workers per study);
#                                                  # each winner goes to $(OUT)/tuned/
#   make -f scripts/leaderboard.mk -j2 recipes     # the project's own recipes on the same protocol:
#                                                  # the oracle student and residual PPO (UCPR-v0),
#                                                  # the clone of mast_route (UCPR-Masts-v1)
#   make -f scripts/leaderboard.mk -n rows         # print the commands only
#
# Nothing outside $(OUT) is written unless asked: BOARD=docs/results writes the rows into the
# shipped leaderboard files, TUNED=configs/agents/leaderboard the sweeps' winners over the shipped
# tuned configs. Every step leaves a stamp in $(OUT)/stamps, so an interrupted run goes on where it
# stopped (make -k keeps going past a failed job). Budgets (docs/results/leaderboard.md): UCPR-v0
# 1,000,000 env steps per seed, UCPR-Masts-v1 100,000 decisions; training seeds 1000, 1100, 1200,
# 1300, 1400 (each run's robots use seed ... seed + n_envs - 1: below the validation seeds 5000+).
SHELL := /bin/bash
.SUFFIXES:
OUT ?= runs/leaderboard-runs
BOARD ?= $(OUT)
TUNED ?= $(OUT)/tuned
PG ?=
UCPR ?= ucpr
# one thread per process: two processes on two cores (torch is set to one thread by ucpr train)
export XLA_FLAGS := --xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1
export OMP_NUM_THREADS := 1
# the SBX model zips of these runs are pickles this make wrote
export UCPR_TRUST_MODEL_PICKLES := 1
S := $(OUT)/stamps
LOG := $(OUT)/logs
LOCK := flock $(OUT)/board.lock
SHIPPED := configs/agents/leaderboard
ALGOS := ppo sac tqc recurrent_ppo
BUDGET_ucpr := 1000000
BUDGET_masts_v1 := 100000
EPISODES_ucpr := 100
EPISODES_masts_v1 := 200
ENV_ucpr := UCPR-v0
ENV_masts_v1 := UCPR-Masts-v1
SHORT_ucpr := v0
SHORT_masts_v1 := masts-v1
# the study of each sweep, as named in its space file (STUDY_<algo>_<task> overrides the default)
STUDY_ppo_ucpr := ppo-v0-200k
study = $(or $(STUDY_$(1)_$(2)),$(1)-$(SHORT_$(2))-lb)
# sweeps: trials and steps per trial of each <algo>_<task> (the space files say the same)
TRIALS_ppo_ucpr := 32
STEPS_ppo_ucpr := 200000
TRIALS_sac_ucpr := 12
STEPS_sac_ucpr := 150000
TRIALS_tqc_ucpr := 12
STEPS_tqc_ucpr := 150000
TRIALS_recurrent_ppo_ucpr := 8
STEPS_recurrent_ppo_ucpr := 150000
TRIALS_ppo_masts_v1 := 12
STEPS_ppo_masts_v1 := 50000
TRIALS_sac_masts_v1 := 6
STEPS_sac_masts_v1 := 30000
TRIALS_tqc_masts_v1 := 6
STEPS_tqc_masts_v1 := 30000
TRIALS_recurrent_ppo_masts_v1 := 8
STEPS_recurrent_ppo_masts_v1 := 30000

ifneq ($(filter sweeps %-w1 %-w2 %-tuned,$(MAKECMDGOALS)),)
ifeq ($(PG),)
$(error sweeps need PG=postgresql://USER@HOST/DB (one study shared by two workers))
endif
endif

.PHONY: rows sweeps recipes
# the rows: every learner with a shipped tuned config (a sweep that has not run has none), but
# those whose 5 seeds at the budget have not been run yet (no leaderboard row): PENDING= runs them
PENDING ?=
ROWS := $(filter-out $(PENDING),$(foreach t,ucpr masts_v1,$(foreach a,$(ALGOS),$(if $(wildcard $(SHIPPED)/$(a)_$(t)_tuned.yaml),$(a)_$(t)))))
rows: $(foreach r,$(ROWS),$(S)/$(r)-eval)
sweeps: $(foreach t,ucpr masts_v1,$(foreach a,$(ALGOS),$(S)/$(a)_$(t)-tuned))

$(S) $(LOG) $(TUNED):
	mkdir -p $@

# $(1) algo, $(2) task
define learner
$(S)/$(1)_$(2)-w1 $(S)/$(1)_$(2)-w2: | $(S) $(LOG)
	$(UCPR) tune --env $(ENV_$(2)) --algo $(1) --space configs/tune/leaderboard/$(1)_$(2).yaml \
	    --n-trials $(TRIALS_$(1)_$(2)) -n $(STEPS_$(1)_$(2)) --pruner none --storage $(PG) \
	    --study-name $(call study,$(1),$(2)) -f $(OUT)/sweeps/$$(notdir $$@) --no-progress > $(LOG)/$$(notdir $$@).log 2>&1
	touch $$@
$(S)/$(1)_$(2)-tuned: $(S)/$(1)_$(2)-w1 $(S)/$(1)_$(2)-w2 | $(TUNED)
	$(UCPR) tune --env $(ENV_$(2)) --algo $(1) --space configs/tune/leaderboard/$(1)_$(2).yaml \
	    --report --storage $(PG) --study-name $(call study,$(1),$(2)) -f $(OUT)/sweeps/report > $(LOG)/$(1)_$(2)-report.log 2>&1
	{ echo "# The leaderboard's tuned config (docs/results/learners.md): the best trial of the sweep"; \
	  echo "# '$(call study,$(1),$(2))', written by \`ucpr tune --report\` and copied here unchanged below this line."; \
	  cat $(OUT)/sweeps/report/tune/$(call study,$(1),$(2))/report/best_config.yaml; } > $(TUNED)/$(1)_$(2)_tuned.yaml
	touch $$@
$(S)/$(1)_$(2)-a: | $(S) $(LOG)
	$(UCPR) train --env $(ENV_$(2)) --algo $(1) --config $(SHIPPED)/$(1)_$(2)_tuned.yaml -n $(BUDGET_$(2)) \
	    --seeds 1000,1100,1200 --eval-freq 0 -f $(OUT)/runs/$(1)_$(2)-a --no-progress > $(LOG)/$(1)_$(2)-a.log 2>&1
	touch $$@
$(S)/$(1)_$(2)-b: | $(S) $(LOG)
	$(UCPR) train --env $(ENV_$(2)) --algo $(1) --config $(SHIPPED)/$(1)_$(2)_tuned.yaml -n $(BUDGET_$(2)) \
	    --seeds 1300,1400 --eval-freq 0 -f $(OUT)/runs/$(1)_$(2)-b --no-progress > $(LOG)/$(1)_$(2)-b.log 2>&1
	touch $$@
$(S)/$(1)_$(2)-eval: $(S)/$(1)_$(2)-a $(S)/$(1)_$(2)-b
	$(LOCK) $(UCPR) evaluate --env $(ENV_$(2)) --episodes $(EPISODES_$(2)) \
	    --model $$$$(ls -d $(OUT)/runs/$(1)_$(2)-[ab]/*/* | sort) --env-kwargs --baselines none --backend batched \
	    --out $(OUT)/eval/$(1)_$(2) --leaderboard $(BOARD)/leaderboard_$(ENV_$(2)).csv --policy-name $(1) \
	    --no-progress > $(LOG)/$(1)_$(2)-eval.log 2>&1
	touch $$@
endef
$(foreach t,ucpr masts_v1,$(foreach a,$(ALGOS),$(eval $(call learner,$(a),$(t)))))

# The recipes that are not a standard learner (docs/results/learners.md), 5 training seeds each,
# within the budgets: the oracle-distilled student of pretrained:UCPR-v0 (180 labelled episodes,
# 90,000 env steps; its episode seeds seed … seed + 179 must not overlap, hence 0, 1000, …),
# residual PPO on the cascade at its config's 400k steps, and the clone of mast_route
# (BC + DAgger; the expert's episodes collected once and shared by the seeds, as the clone of
# pretrained:UCPR-Masts-v1; every labelled decision counts: 800 + 6 x 200 episodes x 40).
RECIPES := student_ucpr residual_ucpr clone_masts_v1
recipes: $(foreach r,$(RECIPES),$(S)/$(r)-eval)
STUDENT_SEEDS := 0,1000,2000,3000,4000
CLONE_SEEDS := 0 1 2 3 4
CLONE_EXPERT := $(OUT)/runs/clone_masts_v1-expert/bc/UCPR-Masts-v1_1/expert_rollouts.npz
CLONE_ARGS := --episodes 800 --dagger 6 --dagger-episodes 200 --epochs 40 --layouts 0-1999 \
    --action-grid expert
$(S)/student_ucpr-a: | $(S) $(LOG)
	$(UCPR) oracle-student --config configs/agents/ppo_ucpr_student_calibrating.yaml \
	    --teacher-forget vibration --dagger 4 --seeds $(STUDENT_SEEDS) -f $(OUT)/runs/student_ucpr \
	    --no-progress > $(LOG)/student_ucpr-a.log 2>&1
	touch $@
$(S)/residual_ucpr-a: | $(S) $(LOG)
	$(UCPR) train --env UCPR-v0 --algo ppo --config configs/agents/ppo_ucpr_cascade_native.yaml \
	    --seeds 1000,1100,1200,1300,1400 --eval-freq 0 -f $(OUT)/runs/residual_ucpr --no-progress \
	    > $(LOG)/residual_ucpr-a.log 2>&1
	touch $@
$(S)/clone_masts_v1-expert: | $(S) $(LOG)
	$(UCPR) imitate --env UCPR-Masts-v1 --episodes 800 --dagger 0 --epochs 1 --layouts 0-1999 \
	    --seed 0 -f $(OUT)/runs/clone_masts_v1-expert --no-progress > $(LOG)/clone_masts_v1-expert.log 2>&1
	touch $@
$(S)/clone_masts_v1-a: $(S)/clone_masts_v1-expert
	for seed in $(CLONE_SEEDS); do \
	    $(UCPR) imitate --env UCPR-Masts-v1 $(CLONE_ARGS) --seed $$seed --expert-data $(CLONE_EXPERT) \
	        -f $(OUT)/runs/clone_masts_v1 --no-progress || exit 1; \
	done > $(LOG)/clone_masts_v1-a.log 2>&1
	touch $@
# the task of each recipe and the name of its leaderboard row
TASK_student_ucpr := ucpr
TASK_residual_ucpr := ucpr
TASK_clone_masts_v1 := masts_v1
NAME_student_ucpr := oracle_student
NAME_residual_ucpr := residual_ppo
NAME_clone_masts_v1 := mast_route_clone
$(foreach r,$(RECIPES),$(S)/$(r)-eval): $(S)/%-eval: $(S)/%-a
	$(LOCK) $(UCPR) evaluate --env $(ENV_$(TASK_$*)) --episodes $(EPISODES_$(TASK_$*)) \
	    --model $$(ls -d $(OUT)/runs/$*/*/* | sort) --env-kwargs --baselines none \
	    --backend batched --out $(OUT)/eval/$* \
	    --leaderboard $(BOARD)/leaderboard_$(ENV_$(TASK_$*)).csv --policy-name $(NAME_$*) \
	    --no-progress > $(LOG)/$*-eval.log 2>&1
	touch $@
