; expect: 5:27 undeclared object or constant `z`
(define (problem b1)
  (:domain blocks)
  (:objects a b)
  (:init (clear a) (clear z) (ontable a) (ontable b) (handempty))
  (:goal (on a b)))
