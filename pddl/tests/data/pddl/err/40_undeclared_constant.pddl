; expect: 6:47 undeclared constant `table`
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (clear ?x) (handempty) (holding ?x))
  (:action put :parameters (?x)
    :precondition (holding ?x) :effect (on ?x table)))
