; expect: 3:12 problem `b1` is for domain `blockz`, but the domain is `BLOCKS`
(define (problem b1)
  (:domain blockz)
  (:objects a b)
  (:init (clear a) (clear b) (ontable a) (ontable b) (handempty))
  (:goal (on a b)))
