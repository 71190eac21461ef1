# A sond sweep as a Kubernetes Indexed Job: completion index i (JOB_COMPLETION_INDEX, from 0)
# runs shard i+1 of 3. Kubernetes does not export the number of completions, so it is given
# to sond as --shards: keep it equal to `completions`. Every pod writes its records and its
# manifest to one shared volume (a ReadWriteMany claim); merge once the Job has completed:
#
#   kubectl apply -f docs/cluster/sweep-job.yaml
#   kubectl wait --for=condition=complete job/sond-sweep --timeout=2h
#   then, in a pod that mounts the claim: sond sweep merge /data/sweep --out /data/sweep/summary.json
#
# The image is one you build with the sond binary and the repository's configs/ in /work
# (e.g. FROM debian:stable-slim, COPY target/release/sond /usr/local/bin/, COPY configs /work/configs).
apiVersion: batch/v1
kind: Job
metadata:
  name: sond-sweep
spec:
  completionMode: Indexed
  completions: 3
  parallelism: 3
  backoffLimit: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: registry.example.com/sond:latest
          workingDir: /work
          command: ["sond"]
          args:
            - sweep
            - run
            - configs/sweeps/sond_lag_noise.json
            - --shards
            - "3"
            - --out
            - /data/sweep
            - --threads
            - "4"
            # a restarted pod keeps its finished jobs and continues the one it was in
            - --resume
          resources:
            requests:
              cpu: "4"
              memory: 1Gi
          volumeMounts:
            - name: out
              mountPath: /data
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: sond-sweep-out
